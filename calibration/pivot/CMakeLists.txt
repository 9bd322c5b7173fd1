# calibration/pivot
