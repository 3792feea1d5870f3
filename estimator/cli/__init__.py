"""The estimator's command-line tools: ``vfts-train`` (:mod:`.train`), ``vfts-eval``
(:mod:`.evaluate`), ``vfts-export`` (:mod:`.export`), ``vfts-synth`` (:mod:`.synth`),
``vfts-record`` (:mod:`.record`), ``vfts-table1`` (:mod:`.table1`: Table I on synthetic data,
generated, trained and evaluated) and ``vfts-camera-check`` (:mod:`.camera_check`: the gripper's
USB camera before the live sensor runs on it)."""
