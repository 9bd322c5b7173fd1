# calibration/hand_eye
