# calibration/corners
