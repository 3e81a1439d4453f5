"""2D detection: marker blobs with tracking and labelling; pose backends behind one interface."""
