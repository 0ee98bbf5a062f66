//! The semantic branch's 2-D encoders. Today: torchvision's ImageNet MobileNetV2
//! ([`mobilenet_v2`]), its weights read from torchvision's own `.pth` under torchvision's state-dict
//! names ([`torchvision_weights`]). The ImageNet preprocessing it was trained with is the policy's
//! ([`crate::policy::imagenet`]). The authors' frozen CLIP ResNet-50 trunk ([`clip_resnet`]), its
//! weights under their names, float16 or float32. The bilinear resize both go through
//! ([`resize`]).

pub mod clip_resnet;
pub mod mobilenet_v2;
pub mod resize;
pub mod torchvision_weights;

pub use mobilenet_v2::{MobileNetV2, MobileNetV2Output};
