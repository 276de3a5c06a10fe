//! Rust twins of WGSL structs: their names, sizes and field offsets, for the naga layout test.

/// The layout of one `#[repr(C)]` struct that has a WGSL twin of the same name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StructLayout {
    pub name: &'static str,
    pub size: usize,
    /// `(field name, byte offset)` in declaration order.
    pub fields: Vec<(&'static str, usize)>,
}

/// A Rust struct mirrored by a WGSL struct of the same name (implemented by [`gpu_struct!`]).
pub trait GpuStruct: bytemuck::Pod {
    fn layout() -> StructLayout;
}

/// A kernel's host constants that the layout test checks against its shader.
#[derive(Clone, Debug)]
pub struct KernelInfo {
    /// Path under `shaders/`.
    pub shader: &'static str,
    pub entry: &'static str,
    pub workgroup_size: [u32; 3],
}

/// Implement [`GpuStruct`] for a `#[repr(C)]` struct: `gpu_struct!(Name { a, b, c });`.
/// Every field must be listed, in order; the layout test compares them with the WGSL twin.
#[macro_export]
macro_rules! gpu_struct {
    ($name:ident { $($field:ident),* $(,)? }) => {
        impl $crate::gpu::layout::GpuStruct for $name {
            fn layout() -> $crate::gpu::layout::StructLayout {
                $crate::gpu::layout::StructLayout {
                    name: stringify!($name),
                    size: ::core::mem::size_of::<$name>(),
                    fields: vec![$((stringify!($field), ::core::mem::offset_of!($name, $field))),*],
                }
            }
        }
        // Fails to compile when a field of the struct is missing from the list.
        const _: fn(&$name) = |x| {
            let $name { $($field: _),* } = x;
        };
    };
}
