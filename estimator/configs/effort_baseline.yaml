# The paper's Effort Baseline (tendon-actuated gripper only; the pneumatic data has no robot efforts).
# An MLP 6 -> 128 -> 128 -> 6 (ReLU) from the six motor efforts (lift, arm, wrist roll, pitch,
# yaw, gripper) to the wrench, trained with the same loss, ground truth and test set as VFTS-Net.
# Authors' config vfts_effort_baseline.yml: LOSS_RATIO 5.600968717041305, dropout 0, batch 32.
# The paper gives no iteration count or batch size for it; the authors' config says batch 32.
# Efforts are standardized with the training set's mean/std (stored in the checkpoint); the
# authors fed raw efforts. The image is read by the data loader but not preprocessed.
model: effort_mlp
gripper: tendon
data_roots: [data/final_dataset_held_out_tasks]
train_split: train
val_split: null
val_fraction: 0.15
test_split: test
pair_tolerance: 0.05
iterations: 300000
batch_size: 32
learning_rate: 1.0e-4
weight_decay: 0.0
dropout: 0.0
loss_weight_c: 5.600968717041305
seed: 0
workers: 4
val_every: 5000
val_batch_size: 256
log_every: 100
output_dir: runs/effort_baseline
amp: false
device: auto
resume: null
