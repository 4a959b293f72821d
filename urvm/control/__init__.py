"""Controllers: sliding mode, H-infinity by LMI, the combined scheme, coupling feedforward."""
