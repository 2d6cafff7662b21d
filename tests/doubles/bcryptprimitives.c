/*
 * bcryptprimitives.dll for Wine 8 (Debian bookworm's), which lacks it: Rust's standard library
 * takes its random numbers from its ProcessPrng on Windows 10 and later, so no Rust program
 * starts under that Wine without it. Put beside the program (the first place Windows looks).
 * ProcessPrng here is RtlGenRandom (advapi32's SystemFunction036), which Wine has.
 * Built by `cargo xtask test` with Debian's mingw-w64; for the Wine tests only, never shipped.
 */
#include <windows.h>
#include <ntsecapi.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG chunk = len > 0x10000000 ? 0x10000000 : (ULONG)len;
        if (!RtlGenRandom(data, chunk)) {
            return FALSE;
        }
        data += chunk;
        len -= chunk;
    }
    return TRUE;
}
