//! Mamdani and Sugeno fuzzy inference with MATLAB semantics and `.fis` file I/O.
