/* A stand-in for a libcompsched.so of another private-tier revision, for
 * test_mpi's abi_mismatch_is_refused: preloaded (LD_PRELOAD), its
 * cs__private_abi, at the same symbol version (abi_skew.map), is the one
 * libcompsched-mpi binds to, as it would bind to a newer library's. */
const char *cs__private_abi(void);

__attribute__((visibility("default"))) const char *cs__private_abi(void)
{
	return "compsched 0.0.0-skew, private ABI 0";
}
