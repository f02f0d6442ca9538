"""Kobilarov's articulated aerial robot (seed 001): the hexrotor + 2-link arm's model for control,
Cayley retraction, IK, reference profiles, the Prop. 2 law, the decoupled baseline and the
registered controller."""
