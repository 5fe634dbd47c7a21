// Image metrics on sRGB images in [0, 1] (height * width * 3, interleaved).
//  - PSNR = -10 log10(MSE) over all pixels and channels.
//  - SSIM (Wang et al. 2004) with an 11x11 Gaussian window, sigma 1.5, K1 0.01, K2 0.03, dynamic
//    range 1, per channel over the 'valid' window positions (no padding), averaged over channels:
//    the convention of the NeRF literature (skimage / TF implementations with gaussian weights).
#pragma once

#include <vector>

namespace pong::reconstruct {

double psnr(const std::vector<float>& a, const std::vector<float>& b);
double ssim(const std::vector<float>& a, const std::vector<float>& b, int width, int height);

}  // namespace pong::reconstruct
