# VFTS-Net on a synthetic dataset from vfts-synth, sized for a 2-core CPU (about 40 minutes of
# training): the image is the same bottom-centre region as the paper's 224 px crop, at 128 px
# (resize the short side to 157 px); ResNet-18 from scratch (no ImageNet weights are
# downloaded), Adam at 1e-3, batch 32. The paper's schedule (300k iterations, batch 4, 224 px,
# ImageNet init) is estimator/configs/vfts_tendon.yaml.
# Run all of it (generate, train, evaluate): vfts-table1 --gripper tendon
model: vfts
gripper: tendon
data_roots: [data/synth_tendon]
train_split: train
val_split: null                 # validation: whole training sessions held out
val_fraction: 0.15
test_split: test                # the held-out environment; evaluation only
pair_tolerance: 0.05
iterations: 2500
batch_size: 32
learning_rate: 1.0e-3
weight_decay: 0.0
lr_schedule: cosine             # 1e-3 down to 5e-5
dropout: 0.0
loss_weight_c: null             # computed on the training samples
jitter: {brightness: 0.3, contrast: 0.3, saturation: 0.3, hue: 0.0}
hflip: false
pretrained: null
preprocess: {resize_short: 157, crop_size: 128, crop_top: 29}
seed: 0
workers: 0
val_every: 500
val_batch_size: 64
log_every: 50
output_dir: runs/synth_tendon/vfts
amp: false
device: cpu
resume: null
