//! Tests over whole blobs.
