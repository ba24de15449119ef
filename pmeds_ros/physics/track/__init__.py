"""Track irregularity: one-sided spatial PSDs (spectra, a registry by name) and the
profiles and unit excitations drawn from them or from measured profiles (irregularity)."""
