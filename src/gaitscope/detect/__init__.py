"""2D detection: marker blobs with tracking and labelling, and pose backends behind one interface."""
