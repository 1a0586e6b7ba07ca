//! SGNG (placeholder)
