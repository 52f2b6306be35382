//! (filled in by the lcs work)
