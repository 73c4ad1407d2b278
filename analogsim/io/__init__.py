"""The file front-end: text reading within a folder, tables, the formats a board comes in."""
