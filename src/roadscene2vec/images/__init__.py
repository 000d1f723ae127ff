"""Image pipeline: detectors, bird's-eye-view projection, calibration, image extraction."""
