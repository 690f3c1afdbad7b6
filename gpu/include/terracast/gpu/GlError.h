#pragma once
// The one place GL errors become terracast values (STYLE.md: translate at one
// boundary): glGetError drained into a Status, and the KHR_debug callback.

#include <string_view>

#include <terracast/core/Result.h>

namespace terracast::gpu {

/// Drains glGetError; failure names `where` and every pending error
/// ("DistancePass::submit: GL_OUT_OF_MEMORY"). @attention a context is current.
Status checkGlError(std::string_view where);

/// Installs the KHR_debug callback (GL 4.3+ or GL_KHR_debug; otherwise does
/// nothing and returns false). Errors and high-severity messages go to stderr as
/// "terracast: GL: ..."; notifications are dropped. @attention a context is current.
bool installGlDebugCallback();

}  // namespace terracast::gpu
