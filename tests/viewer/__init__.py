"""toolkit.viewer: the meshcat viewer, in-process and in a browser."""
