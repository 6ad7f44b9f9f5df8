"""gaitgap_sim: the MuJoCo side of gaitgap (scene composition and the lockstep sim process)."""
