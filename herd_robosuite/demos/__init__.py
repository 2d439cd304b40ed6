"""From a human demonstration to robot states: DexYCB loading, synthetic demos, retargeting onto the Adroit hand."""
