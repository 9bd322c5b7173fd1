# Offline calibration tools (one folder each, library + thin app).
