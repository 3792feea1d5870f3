"""Running VFTS-Net on the robot: the live sensor (:mod:`.live`), the filters behind it
(:mod:`.filtering`), the inference backends (:mod:`.backends`), ONNX export (:mod:`.export`),
int8 quantization (:mod:`.quantize`) with its calibration frames (:mod:`.calibration`), its
check before a graph is kept (:mod:`.int8_check`), the CPU features it depends on
(:mod:`.int8_cpu`) and the emulation of either kind of CPU (:mod:`.int8_emulator`), and the
preprocessing inside the ONNX graph (:mod:`.onnx_preprocess`). The image check in front of the
network is :mod:`estimator.model.image_check`."""
