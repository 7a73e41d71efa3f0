//! Context-free grammars over formulas (leftmost derivations), the alphabet of the grammar VAE.
