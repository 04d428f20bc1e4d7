"""The measurements and analyses the studies are made of: the registry's machinery (`Study`, `Measurement`,
`Bound`), the fresh trials of a store's optima and curves, the reachable space, the proxy, and one module per
study's measurements and tables. A study (quadlearn.studies) declares; this layer computes, and never imports a
study: a measurement reaches another study's stores only through the bound study it is given (`Bound.other`).
"""
