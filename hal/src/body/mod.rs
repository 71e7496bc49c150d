//! Body-level skills (issue 5).
