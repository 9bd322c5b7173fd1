# Offline calibration tools (one folder each, library + thin app).
add_subdirectory(camera)
add_subdirectory(synthetic)
add_subdirectory(hand_eye)
add_subdirectory(pivot)
add_subdirectory(corners)
add_subdirectory(psvs)
add_subdirectory(recording)
add_subdirectory(tools)
