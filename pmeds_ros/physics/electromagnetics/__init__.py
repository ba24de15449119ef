"""The magnet unit's electromagnetics: the Halbach array (halbach), conducting plates
(conductor), Fourier quadrature (spectral), forces between a source spectrum and a moving
plate (plate_forces), lift/drag/lateral force over the track (levitation), end-field
damping (end_damping), the configured model (model), tables with exact derivatives
(force_tables) and the forces on every unit for one step (magnet_forces)."""
