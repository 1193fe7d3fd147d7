/* The one header ipopt-sys binds. build.rs adds the include directories and, for an Ipopt
 * 3.14 install (headers in include/coin-or/), defines IPOPT_SYS_COIN_OR. */
#if defined(IPOPT_SYS_COIN_OR)
#include <coin-or/IpStdCInterface.h>
#else
#include <coin/IpStdCInterface.h>
#endif
/* The HSL loader's entry points (LSL_setMA27: hand Ipopt MA27-compatible functions), when the
 * install ships HSLLoader.h (Debian's 3.11.9 does); build.rs defines IPOPT_SYS_HSL_LOADER then. */
#if defined(IPOPT_SYS_HSL_LOADER)
#include <HSLLoader.h>
#endif
