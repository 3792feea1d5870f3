"""VFTS-Net (:mod:`.net`, on the ResNet of :mod:`.resnet`), the Effort Baseline
(:mod:`.effort_baseline`), the model kinds (:mod:`.kinds`), the released model's preprocessing
(:mod:`.preprocess`) and checkpoints (:mod:`.checkpoint`)."""
