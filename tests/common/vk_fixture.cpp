#include "tests/common/vk_fixture.h"
