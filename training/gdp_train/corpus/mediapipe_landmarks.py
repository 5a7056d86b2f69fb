"""MediaPipe face-mesh landmark indices the rig and the metrics use (FACEMESH_LIPS and the eye
contours of @mediapipe/face_mesh), left-to-right as MediaPipe lists them."""

UPPER_INNER = [78, 191, 80, 81, 82, 13, 312, 311, 310, 415, 308]
LOWER_INNER = [78, 95, 88, 178, 87, 14, 317, 402, 318, 324, 308]
UPPER_OUTER = [61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291]
LOWER_OUTER = [61, 146, 91, 181, 84, 17, 314, 405, 321, 375, 291]
CORNERS = [61, 291, 78, 308]
EYES = {  # side: (upper lid, lower lid)
    "R": ([246, 161, 160, 159, 158, 157, 173], [7, 163, 144, 145, 153, 154, 155]),
    "L": ([466, 388, 387, 386, 385, 384, 398], [249, 390, 373, 374, 380, 381, 382]),
}
