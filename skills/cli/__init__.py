"""The skills' command-line tools, above the harness: ``vfts-tasks`` (:mod:`.tasks`), the
scripted task trials on the simulated Stretch or the real one; ``vfts-robustness``
(:mod:`.robustness`), the trials swept over the simulated sensor's error and latency; and the
page of every tool's options, ``docs/cli.md`` (:mod:`.cli_docs`)."""
