"""The data VFTS-Net learns from: the authors' dataset layout on disk (:mod:`.layout`), a
split's index of sessions (:mod:`.index`), each session's images paired with its F/T files and
robot states by timestamp (:mod:`.pairing`), the train, validation and test samples
(:mod:`.splits`), the recorder that writes sessions in the layout (:mod:`.recording`), the
samples as tensors (:mod:`.torch_dataset`), their augmentation (:mod:`.augment`) and a training
run's batches (:mod:`.loaders`).

:mod:`.layout` and :mod:`.recording` need no torch, so a recorder on the robot imports them
alone; this initializer imports nothing.
"""
