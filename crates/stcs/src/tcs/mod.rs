//! (filled in by the tcs work)
