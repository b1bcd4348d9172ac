//! World files: the RON schema, its validation and error reporting.
