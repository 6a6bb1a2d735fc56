"""Balance at the robot's physical limit: the push ceiling (:mod:`.ceiling`)."""
