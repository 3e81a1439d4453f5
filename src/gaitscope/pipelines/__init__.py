"""The end-to-end set-ups (stereo, RGB-D, camera + walkway) as composable steps."""
