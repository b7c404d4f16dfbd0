"""The MiniMover-5 / ARMBASIC application: the @ commands on the emulated
Model I (StepRunner, ArmSession), their reports and measurements, the static
model of Table 17, step analysis and plots, the timing experiment, both
check-outs, ARMBASIC as the host of Level II BASIC, and the stacking lesson
(docs/architecture.md)."""
