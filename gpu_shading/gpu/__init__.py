"""GPU plumbing shared by both GPU backends: adapter choice, WGSL loading, packing."""
