"""The scene stage: OSM buildings or existing scenes to ray-traceable city scenes."""
