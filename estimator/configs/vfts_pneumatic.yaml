# VFTS-Net for the pneumatic (SoftGripping, "soft") gripper, the paper's settings.
# Paper Sec. IV: ResNet-18 (ImageNet init), Adam, lr 1e-4, batch 4, 300k iterations,
# loss = mse(F) + c * mse(T). Authors' config vfts_final_model_soft.yml: dropout 0.25,
# TRANSFORM [crop_soft, lighting] (bottom-centre crop, left 84; colour jitter 0.5/0.5/0.5, hue 0),
# LOSS_RATIO 9.293692060212717.
# Run: python -m estimator.cli.train --config estimator/configs/vfts_pneumatic.yaml \
#        --set data_roots='[data/vfts_soft_final]' --set pretrained=resnet18-f37072fd.pth
model: vfts
gripper: pneumatic              # PreprocessConfig(gripper="pneumatic"): crop columns [84, 308) of 275x366
data_roots: [data/vfts_soft_final]
train_split: train
val_split: null                 # the authors' release has no val split: hold out whole training sessions
val_fraction: 0.15
test_split: test                # evaluation only; never used for model selection
pair_tolerance: 0.05            # s, |t_image - t_ft| when pairing files by timestamp
iterations: 300000
batch_size: 4
learning_rate: 1.0e-4
weight_decay: 0.0
dropout: 0.25
loss_weight_c: 9.293692060212717
jitter: {brightness: 0.5, contrast: 0.5, saturation: 0.5, hue: 0.0}
hflip: false                    # the paper mentions flips; the authors' final config has none
pretrained: null                # path to a local torchvision resnet18 ImageNet file (resnet18-f37072fd.pth)
seed: 0
workers: 4
val_every: 5000
val_batch_size: 16
log_every: 100
output_dir: runs/vfts_pneumatic
amp: false                      # true: bf16/fp16 autocast + GradScaler, CUDA only
device: auto
resume: null
