"""altr: reproduction of "Transferable Representation Learning in Vision-and-Language
Navigation" (Huang, Jain et al., ICCV 2019).

Subpackages: `altr.data` (R2R formats, features, the embedded world), `altr.models`
(encoders, alignment and coherence heads), `altr.pretrain` (CMA/NVS training), `altr.eval`
(official R2R metrics). The graph work lives in the native module `altr_core`.
"""

__version__ = "0.1.0"
