"""The estimator's command-line tools: ``vfts-train`` (:mod:`.train`), ``vfts-eval``
(:mod:`.evaluate`), ``vfts-export`` (:mod:`.export`), ``vfts-synth`` (:mod:`.synth`) and
``vfts-record`` (:mod:`.record`)."""
