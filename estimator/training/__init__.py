"""Training VFTS-Net and the Effort Baseline: the config (:mod:`.config`), the loss
(:mod:`.loss`), the loop (:mod:`.trainer`) and its log (:mod:`.log`)."""
