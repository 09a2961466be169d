/* Test-only stand-in for Windows' bcryptprimitives.dll, which Debian's wine 8 does not ship.
 * Rust's standard library (1.78 and later) imports ProcessPrng from it on Windows for its
 * random hash-map keys; real Windows 10/11 has it. This stand-in exports ProcessPrng only and
 * fills the buffer through RtlGenRandom (advapi32's SystemFunction036, which wine implements).
 * Built by scripts/test-windows.sh with MinGW and placed beside the executable under wine;
 * never shipped in an FMU. See docs/windows.md. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    while (length > 0) {
        ULONG chunk = length > 0x40000000u ? 0x40000000u : (ULONG)length;
        if (!SystemFunction036(data, chunk))
            return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
