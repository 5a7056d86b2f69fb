//! Choosing a graphics adapter: a hardware GPU when there is one, else the software rasteriser
//! (lavapipe / llvmpipe), so the viewer and its tests run on machines without a GPU.

/// True for CPU (software) adapters.
pub fn is_software(info: &wgpu::AdapterInfo) -> bool {
    info.device_type == wgpu::DeviceType::Cpu
}

/// The adapter to use among `adapters`: the first discrete or integrated GPU, else any other.
pub fn pick_adapter(adapters: &[wgpu::Adapter]) -> Option<wgpu::Adapter> {
    let rank = |a: &wgpu::Adapter| match a.get_info().device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    adapters.iter().min_by_key(|a| rank(a)).cloned()
}

/// "llvmpipe (LLVM 15.0.6, 256 bits) — software, Vulkan"
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!(
        "{} — {}, {:?}",
        info.name,
        if is_software(info) {
            "software"
        } else {
            "hardware"
        },
        info.backend
    )
}
