"""The estimator's command-line tools: ``vfts-train`` (:mod:`.train`), ``vfts-synth``
(:mod:`.synth`) and ``vfts-record`` (:mod:`.record`)."""
