"""Robot backends: move the sensor in the work frame."""
