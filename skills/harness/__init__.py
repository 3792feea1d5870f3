"""What exercises the skills, above them: scripted trials on the simulated Stretch
(:mod:`.trials`), the same trials with a fault injected (:mod:`.faults`, :mod:`.fault_trials`),
trials on the real robot (:mod:`.robot_trials`) and their JSON-lines logs (:mod:`.trial_log`).
The skills never import it."""
