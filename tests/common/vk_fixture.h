// (being written) Vulkan test fixture with the Khronos validation layer on.
#pragma once
