"""Edge perception (the ``perception`` plugin kind, ``conf/perception/*.yaml``): a contact's frames to an edge estimate."""
