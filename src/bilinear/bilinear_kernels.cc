#include "bilinear_kernels.h"

#include <cstdlib>
#include <cstring>

#include "psfm/kernels/bilinear_steps.h"

namespace psfm {
namespace bilinear_kernels {

const Kernels& PortableKernels() {
  using Backend = kernels::PortableBackend<double>;
  static const Kernels table{&Backend::CameraNormalProducts, &Backend::PointNormalProducts,
                             &Backend::FrameCost, Backend::kName};
  return table;
}

const Kernels* Avx2Kernels() {
  using Backend = kernels::Avx2Backend;
  static const Kernels table{&Backend::CameraNormalProducts, &Backend::PointNormalProducts,
                             &Backend::FrameCost, Backend::kName};
  return Backend::Available() ? &table : nullptr;
}

const Kernels& SelectKernels() {
  const char* simd = std::getenv("PSFM_SIMD");
  if (simd && std::strcmp(simd, "portable") == 0) return PortableKernels();
  const Kernels* avx2 = Avx2Kernels();
  return avx2 ? *avx2 : PortableKernels();
}

}  // namespace bilinear_kernels
}  // namespace psfm
