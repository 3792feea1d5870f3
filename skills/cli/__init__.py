"""The skills' command-line tools, above the harness: ``vfts-tasks`` (:mod:`.tasks`), the
scripted task trials on the simulated Stretch or the real one."""
