"""The leader's NMPC (CasADi) node: tracks the reference with the structure model and commands R1's thrusters."""
