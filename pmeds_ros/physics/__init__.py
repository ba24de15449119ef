"""Physics core: plain numpy/scipy, SI units, no ROS imports. It runs a whole simulation
in one process (`simulation.monolithic`); the node graph calls the same functions.

Subpackages, in the order a run uses them:
    electromagnetics  the magnet unit: Halbach source, conducting plates, spectral
                      plate forces, levitation/drag/guidance, end-field damping,
                      force tables with exact derivatives, per-unit forces of a step
    track             irregularity spectra (a registry) and the excitation of each unit
    vehicles          vehicle models (a registry): single unit, full car; trim and
                      the linearisation at trim
    simulation        the exact block integrator and the monolithic reference run
    ride              ride metrics (Sperling, RMS, peak) and ISO 2631 / EN 12299 weightings

Modules: arrays (array types), constants, control (actuator commands and their checks),
scenario (the typed scenario of a run).
"""
