"""VFTS-Net (:mod:`.net`, on the ResNet of :mod:`.resnet`), the Effort Baseline
(:mod:`.effort_baseline`), the released model's preprocessing (:mod:`.preprocess`),
checkpoints (:mod:`.checkpoint`), and the check of the camera frames a model was not trained
for (:mod:`.image_check`, with what it measures in :mod:`.image_measures` and its settings in
:mod:`.image_check_config`)."""
