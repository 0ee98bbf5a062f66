//! The semantic branch's 2-D encoders and how the network reads them. The frozen trunk a network
//! is built with ([`encoder`]): torchvision's ImageNet MobileNetV2 ([`mobilenet_v2`]), its weights
//! read from torchvision's own `.pth` under torchvision's names ([`torchvision_weights`]), or the
//! authors' CLIP ResNet-50 trunk ([`clip_resnet`]), its weights under their names, float16 or
//! float32. The preprocessing each was trained with is the policy's ([`crate::policy::imagenet`],
//! [`crate::policy::clip_input`]). The bilinear resize ([`resize`]), and the same interpolation
//! read at the points' pixels alone ([`taps`]). The slot both networks read them through
//! ([`slot`]).

pub mod clip_resnet;
pub mod encoder;
pub mod mobilenet_v2;
pub mod resize;
pub mod slot;
pub mod taps;
pub mod torchvision_weights;

pub use encoder::{MOBILENET_V2_LAYER, SemanticEncoder, SemanticTrunk};
pub use mobilenet_v2::{MobileNetV2, MobileNetV2Output};
pub use slot::SemanticNetwork;
pub use taps::{PixelTaps, TapTensors, pixels_from_flat};
