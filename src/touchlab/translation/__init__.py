"""Real-to-sim image translation (the ``translator`` plugin kind, ``conf/translator/*.yaml``): a network that maps a
real tactile image to the simulated one at the same pose, run in front of a sim-trained pose model."""
