//! Drawing formations and results (SVG and PNG).
