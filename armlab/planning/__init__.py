"""Planning: turning detections into checked pick-and-place motions."""
