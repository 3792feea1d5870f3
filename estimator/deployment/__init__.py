"""Running VFTS-Net on the robot: the live sensor (:mod:`.live`), the image check in front of it
(:mod:`.image_check`), the filters behind it (:mod:`.filtering`), the inference backends and
ONNX export (:mod:`.backends`), int8 quantization (:mod:`.quantize`) and its checks on this CPU
(:mod:`.int8_check`, :mod:`.int8_cpu`), and the preprocessing inside the ONNX graph
(:mod:`.onnx_preprocess`)."""
