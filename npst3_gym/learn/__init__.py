"""Learning style policies without TD3's critic: the torch twin of the stepping rule (:mod:`.rollout`),
the direct optimiser, behaviour cloning with DAgger, refinement through the kinematic body, the
validation scorer and run folders (checkpoints that survive a crash)."""
