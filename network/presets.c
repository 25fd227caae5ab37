/* The preset platforms, written in the platform text form (docs/network.md)
 * so that they pass the same checks as a user's file.  Every value is cited
 * or derived here; the comments travel with the text and are dropped by
 * the parser.  Where a source gives a range or a requirement rather than a
 * measurement, the comment says so. */
#include <stdio.h>
#include <string.h>

#include "net.h"

static const struct preset {
	const char *name, *summary, *text;
} presets[] = {
	{"xt4", "the paper's Cray XT4 (Franklin): SeaStar 3D torus, 2 ranks per node",
	 /* The seed paper, section 5: Franklin, 9660 nodes, each a dual-core
	  * 2.6 GHz Opteron on its own SeaStar2 router, 3D torus.  Franklin's
	  * full torus held all 9660 compute nodes plus service nodes; a job got
	  * the next free nodes of ALPS's node list, not a compact sub-torus, so
	  * a 512-node job spanned parts of several planes.  8x8x8 (512 nodes,
	  * 1024 ranks at 2 per node) is the compact case for N <= 1024; set
	  * `mapping = random:SEED` on a larger torus for a scattered job. */
	 "name = xt4\n"
	 "topology = torus 8x8x8\n"
	 "ranks_per_node = 2   # dual-core nodes, one rank per core (paper, section 5)\n"
	 "cores_per_node = 2\n"
	 /* Brightwell, Hudson, Pedretti, Riesen, Underwood, "Portals 3.3 on the
	  * Sandia/Cray Red Storm system", IPDPS 2005: the SeaStar network
	  * delivers 1.5 GB/s per direction into each node and 2.0 GB/s per
	  * direction on each link; one-way MPI latency 2 us between nearest
	  * neighbours, 5 us between the farthest nodes.  (These are the
	  * SeaStar's design requirements; the XT4's SeaStar2 kept the NIC's
	  * HyperTransport path and raised link rates, so the links here are if
	  * anything slow, which favours no algorithm: every flow is NIC-bound
	  * first.) */
	 "link_bandwidth = 2.0e9\n"
	 "injection_bandwidth = 1.5e9\n"
	 "ejection_bandwidth = 1.5e9\n"
	 "latency = 2e-6       # nearest-neighbour MPI latency (Brightwell et al. 2005)\n"
	 /* (5 us - 2 us) spread over the 12 hops of an 8x8x8 torus' farthest
	  * pair would be 0.25 us a hop; Red Storm's farthest pair was much
	  * farther (a 27x20x24 machine), so 0.1 us a hop (3 us over its ~30
	  * hops of a folded torus) is the derived figure used. */
	 "link_latency = 1e-7\n"
	 /* Intra-node MPI on the dual-core Opteron: a single-copy through
	  * memory, DDR2-667 dual channel 10.7 GB/s peak (AMD's figure), half
	  * of it for a copy's read and write; Nemesis-style shared-memory
	  * latency under a microsecond (Buntinas, Mercier, Gropp, CCGrid
	  * 2006). */
	 "loopback_bandwidth = 5.3e9\n"
	 "loopback_latency = 1e-6\n"
	 /* Portals offloads matching to the SeaStar's PowerPC: the host's
	  * per-message cost is inside the measured latency above. */
	 "send_overhead = 0\n"
	 "recv_overhead = 0\n"
	 "eager_limit = 128000  # MPICH_MAX_SHORT_MSG_SIZE default (paper, section 5)\n"
	 /* The SeaStar has one transmit and one receive DMA engine (Brightwell
	  * et al., "Initial performance evaluation of the Cray SeaStar
	  * interconnect", Hot Interconnects 2005); each works one message at a
	  * time. */
	 "tx_inflight = 1\n"
	 "rx_inflight = 1\n"
	 /* The paper did not optimise its code ("We did not implement
	  * particular optimization techniques", section 5): a loop over the
	  * destinations in rank order is the plain implementation. */
	 "send_order = plain\n"
	 /* Equation 10's default B_blend (cs_net_default): an assumption for the
	  * 2.6 GHz Opteron, not a measurement on an XT4. */
	 "blend_rate = 1.2e9\n"
	 "mapping = linear\n"},
	{"fat-tree", "an InfiniBand HDR fat tree: 16-ary 3-tree of 4096 nodes, 8 ranks per node",
	 /* A current cluster: NVIDIA Quantum HDR switches (40 ports of 200 Gb/s,
	  * NVIDIA's data sheet) as a 16-ary 3-tree (16 down, 16 up per switch
	  * within the port count), ConnectX-6 HDR NICs: 200 Gb/s = 25 GB/s
	  * each way; MPI latency about 1 us (NVIDIA quotes 0.6 us for the
	  * adapter; Open MPI over UCX adds software).  One rank per GPU, 8 GPUs
	  * a node, on 2 x 64 cores. */
	 "name = fat-tree\n"
	 "topology = fat-tree 16 3\n"
	 "oversubscription = 1\n"
	 "ranks_per_node = 8\n"
	 "cores_per_node = 128\n"
	 "link_bandwidth = 25e9\n"
	 "injection_bandwidth = 25e9\n"
	 "ejection_bandwidth = 25e9\n"
	 "latency = 1e-6\n"
	 "link_latency = 1e-7    # a Quantum switch traversal is 130 ns (data sheet)\n"
	 /* intra-node: measured here, compsched-mpi calibrate's ping-pong of two
	  * ranks on the EPYC machine of BENCHMARKS.md (`here`, 2026-12-16): a
	  * stand-in for one socket's shared memory; 8 ranks on 128 cores are
	  * not oversubscribed, so no loopback_by_ranks */
	 "loopback_bandwidth = 1.96e10\n"
	 "loopback_latency = 4.18e-7\n"
	 "send_overhead = 0\n"
	 "recv_overhead = 0\n"
	 /* UCX switches to rendezvous (zero-copy get) above about 8 KiB on
	  * InfiniBand (UCX_RNDV_THRESH=auto, the UCX documentation's FAQ) */
	 "eager_limit = 8192\n"
	 /* RDMA NICs keep many transfers going (their queue pairs): no limit */
	 "tx_inflight = 0\n"
	 "rx_inflight = 0\n"
	 "send_order = plain\n"
	 /* measured here: calibrate's blend of two dense sources (`here`) */
	 "blend_rate = 2.94e10\n"
	 "mapping = linear\n"},
	{"dragonfly", "a Slingshot-class dragonfly: 17 groups of 16 routers, 8 nodes a router",
	 /* HPE Cray EX / Slingshot: Rosetta switches of 64 ports at 200 Gb/s
	  * (25 GB/s), Cassini NICs at 200 Gb/s, dragonfly of fully connected
	  * groups (Kim, Dally, Scott, Abts, ISCA 2008; De Sensi et al., "An
	  * in-depth analysis of the Slingshot interconnect", SC20: 2 us MPI
	  * latency across the machine, 25 GB/s per link).  17 groups is the
	  * balanced a*h+1 with h = 1 global link per router; real machines run
	  * several global links between two groups, so the single link here is
	  * a lower bound on global bandwidth. */
	 "name = dragonfly\n"
	 "topology = dragonfly 17 16 8\n"
	 "global_bandwidth = 25e9\n"
	 "ranks_per_node = 4\n"
	 "cores_per_node = 64\n"
	 "link_bandwidth = 25e9\n"
	 "injection_bandwidth = 25e9\n"
	 "ejection_bandwidth = 25e9\n"
	 "latency = 1.5e-6\n"
	 "link_latency = 1.5e-7   # Rosetta traversal about 350 ns worst case (De Sensi et al.)\n"
	 "loopback_bandwidth = 1.96e10  # measured here, as fat-tree\n"
	 "loopback_latency = 4.18e-7\n"
	 "send_overhead = 0\n"
	 "recv_overhead = 0\n"
	 "eager_limit = 16384   # Cray MPICH's MPICH_GNI/OFI default eager threshold (Cray MPICH man page)\n"
	 "tx_inflight = 0\n"
	 "rx_inflight = 0\n"
	 "send_order = plain\n"
	 "blend_rate = 2.94e10  # measured here, as fat-tree\n"
	 "mapping = linear\n"},
	{"frontier", "OLCF Frontier (HPE Cray EX): Slingshot-11 dragonfly of 74 groups, 4 NICs and 8 ranks a node",
	 /* The machine as OLCF and HPE describe it (Frontier User Guide;
	  * Atchley et al., "Frontier: Exploring Exascale", SC23; summarised in
	  * G. Lockwood's notes on Frontier): 74 compute cabinets, each one
	  * dragonfly group of 32 Slingshot (Rosetta) switches of 64 ports at
	  * 200 Gb/s, all-to-all inside the group; a switch has up to 16 ports
	  * down to endpoints (NICs), 31 to the other switches of its group and
	  * up to 16 to other groups; every two groups are joined by 4 links.
	  * 128 nodes a group, each with 4 Slingshot-11 (Cassini) NICs: 512
	  * endpoints, 16 a switch.  74 x 32 x 16 / 4 = 9472 nodes (the machine
	  * has 9408 compute nodes: half a cabinet fewer).  A node's four NICs
	  * take four consecutive endpoints (one switch serves four nodes): our
	  * choice, the sources do not say which switch each NIC reaches. */
	 "name = frontier\n"
	 "topology = dragonfly 74 32 16\n"
	 "global_links = 4\n"
	 "global_bandwidth = 25e9   # one 200 Gb/s Slingshot link\n"
	 /* Slingshot routes adaptively (the ALCF and NERSC Slingshot pages:
	  * fully dynamic, congestion-aware routing).  The model's UGAL (run.c)
	  * is that, but every global link then carries every group's flows, and
	  * the exact max-min engine's cost grows past a minute a timing beyond
	  * 16K ranks (BENCHMARKS.md); Valiant's routes are what adaptive
	  * routing comes to under the group-to-group traffic of compositing's
	  * partner stages (Kim et al., ISCA 2008: UGAL matches Valiant on
	  * adversarial traffic, minimal on uniform), and cost twice the global
	  * bytes of uniform traffic, which UGAL would route minimally: direct
	  * send and wide radix-k rounds are timed pessimistically here
	  * (docs/network.md).  `--set routing=ugal` for jobs of a few thousand
	  * ranks. */
	 "routing = valiant\n"
	 /* One rank per MI250X GCD, 8 a node, the layout OLCF's guide
	  * recommends; each MI250X (two GCDs) has its own NIC (the guide's
	  * node diagram), so local ranks 2k and 2k+1 use NIC k. */
	 "ranks_per_node = 8\n"
	 "nics_per_node = 4\n"
	 "nic_binding = 0 0 1 1 2 2 3 3\n"
	 /* 64-core AMD EPYC 7A53 (Trento), 56 of them for the job in OLCF's
	  * low-noise mode */
	 "cores_per_node = 56\n"
	 "link_bandwidth = 25e9\n"
	 "injection_bandwidth = 25e9\n"
	 "ejection_bandwidth = 25e9\n"
	 /* De Sensi et al., "An in-depth analysis of the Slingshot
	  * interconnect", SC20: about 2 us MPI latency across the machine;
	  * a Rosetta traversal as the dragonfly preset takes it */
	 "latency = 2e-6\n"
	 "link_latency = 1.5e-7\n"
	 /* inside a node: a copy through the node's memory, read and write,
	  * so half its 204.8 GB/s DDR4 peak (OLCF's figure), for all the
	  * node's messages at once (derived, not measured); the latency is
	  * calibrate's shared-memory ping-pong here (`here`, 2026-12-16) */
	 "loopback_bandwidth = 1.024e11\n"
	 "loopback_latency = 4.18e-7\n"
	 "send_overhead = 0\n"
	 "recv_overhead = 0\n"
	 "eager_limit = 16384   # Cray MPICH's default eager threshold (Cray MPICH man page)\n"
	 "tx_inflight = 0\n"
	 "rx_inflight = 0\n"
	 "send_order = plain\n"
	 /* measured here: calibrate's blend of two dense sources on this
	  * machine's EPYC core (`here`), a stand-in for a Trento core; 8 ranks
	  * on 56 cores blend without sharing one */
	 "blend_rate = 2.94e10\n"
	 "mapping = linear\n"},
	{"aurora", "ALCF Aurora (HPE Cray EX): Slingshot-11 dragonfly of 166 groups, 8 NICs and 12 ranks a node",
	 /* Ibeid et al., "Scaling MPI Applications on Aurora", arXiv
	  * 2512.04291 (2025): 10,624 nodes; a one-dimensional dragonfly of 166
	  * compute groups, each 32 Rosetta switches all-to-all, each switch
	  * connected to two nodes; 8 Cassini NICs a node (ALCF: "8 fabric
	  * endpoints per node"), so 16 endpoints a switch and 512 a group;
	  * every two compute groups joined by two links.  166 x 32 x 16 / 8 =
	  * 10,624 nodes. */
	 "name = aurora\n"
	 "topology = dragonfly 166 32 16\n"
	 "global_links = 2\n"
	 "global_bandwidth = 25e9   # one 200 Gb/s Slingshot link\n"
	 "routing = valiant         # for Slingshot's adaptive routing, as frontier's\n"
	 /* Two 52-core Xeon Max 9470 and six Ponte Vecchio GPUs of two tiles:
	  * one rank per tile, 12 a node, the layout ALCF's job examples use.
	  * The NICs: four by each socket; ranks 0-5 on socket 0 and 6-11 on
	  * socket 1, each on a NIC of its socket, round robin (our choice). */
	 "ranks_per_node = 12\n"
	 "nics_per_node = 8\n"
	 "nic_binding = 0 1 2 3 0 1 4 5 6 7 4 5\n"
	 "cores_per_node = 104\n"
	 "link_bandwidth = 25e9\n"
	 "injection_bandwidth = 25e9\n"
	 "ejection_bandwidth = 25e9\n"
	 "latency = 2e-6         # Slingshot MPI latency across the machine (De Sensi et al., SC20)\n"
	 "link_latency = 1.5e-7\n"
	 /* inside a node: half of the node's DDR5 bandwidth, 5.31 PB/s over
	  * the 10,624 nodes in the Aurora paper (500 GB/s a node), as
	  * frontier's; the latency measured here */
	 "loopback_bandwidth = 2.5e11\n"
	 "loopback_latency = 4.18e-7\n"
	 "send_overhead = 0\n"
	 "recv_overhead = 0\n"
	 "eager_limit = 16384   # as frontier: Cray MPICH on Slingshot\n"
	 "tx_inflight = 0\n"
	 "rx_inflight = 0\n"
	 "send_order = plain\n"
	 "blend_rate = 2.94e10  # measured here, a stand-in for a Sapphire Rapids core (as frontier)\n"
	 "mapping = linear\n"},
	{"bgp", "ANL Intrepid (IBM Blue Gene/P): 3D torus of 40,960 quad-core nodes, a job on its own block",
	 /* IBM Blue Gene team, "Overview of the IBM Blue Gene/P project", IBM
	  * J. Res. & Dev. 52 (2008): a node is a quad-core 850 MHz PowerPC 450
	  * with 2 GiB of DDR2 at 13.6 GB/s; the torus links run at 3.4 Gb/s
	  * (425 MB/s) each way, six a node, fed by the node's DMA engine.
	  * Intrepid: 40 racks of 1024 nodes, 80 midplanes of 8 x 8 x 8; a job
	  * runs in a partition of whole midplanes that is a torus of its own.
	  * 40 x 32 x 32 is our arrangement of the 80 midplanes (5 x 4 x 4);
	  * torus_block = 8x8x8 gives a job the fewest midplanes that hold it,
	  * the most cubic box of them (cs__net_job_platform).  A job of fewer
	  * than 512 nodes, a mesh on Blue Gene/P, is taken as one midplane's
	  * torus. */
	 "name = bgp\n"
	 "topology = torus 40x32x32\n"
	 "torus_block = 8x8x8\n"
	 "ranks_per_node = 4   # virtual node mode: one rank a core\n"
	 "cores_per_node = 4\n"
	 "link_bandwidth = 425e6\n"
	 /* the DMA engine can drive all six links at once (ibid.): a node
	  * injects and receives at up to their sum */
	 "injection_bandwidth = 2.55e9\n"
	 "ejection_bandwidth = 2.55e9\n"
	 /* 3 us: the order of BG/P's MPI latency between neighbours, which
	  * DCMF brings close to the hardware's (Kumar et al., "The Deep
	  * Computing Messaging Framework", ICS 2008); our rounding, not a
	  * quoted figure.  Per hop: BG/L's torus router takes under 100 ns a
	  * hop (Adiga et al., "Blue Gene/L torus interconnection network", IBM
	  * J. Res. & Dev. 49, 2005); BG/P's is the same design. */
	 "latency = 3e-6\n"
	 "link_latency = 1e-7\n"
	 /* inside a node: a copy through the 13.6 GB/s memory, read and
	  * write, so half of it (derived, not measured) */
	 "loopback_bandwidth = 6.8e9\n"
	 "loopback_latency = 1e-6\n"
	 "send_overhead = 0\n"
	 "recv_overhead = 0\n"
	 /* DCMF's eager limit, 1200 bytes by default (IBM System Blue Gene
	  * Solution: Blue Gene/P Application Development, SG24-7287,
	  * DCMF_EAGER) */
	 "eager_limit = 1200\n"
	 /* the DMA engine works many descriptors at once (its injection FIFOs) */
	 "tx_inflight = 0\n"
	 "rx_inflight = 0\n"
	 "send_order = plain\n"
	 /* derived, not measured: an over reads two pixels and writes one, 48
	  * B per 32 B of input; a core's quarter of the node's 13.6 GB/s is
	  * 3.4 GB/s, so 3.4e9 x 32 / 48 bytes of input a second (the core's
	  * double FPU, 3.4 GFlop/s, would do more: memory binds) */
	 "blend_rate = 2.27e9\n"
	 "mapping = linear\n"},
	{"crossbar", "equation 8's machine: each rank its own full-duplex link into a non-blocking switch",
	 /* The contention-free case and the check against equation 8: one rank
	  * per node, its NIC the only resource, equation 10's default rates
	  * (cs_net_default), one message sent and one received at a time (so
	  * that latencies add up per send and per receive as equation 5 says),
	  * messages in staggered order, and no rendezvous. */
	 "name = crossbar\n"
	 "topology = crossbar\n"
	 "ranks_per_node = 1\n"
	 "cores_per_node = 1\n"
	 "link_bandwidth = 1.6e9\n"
	 "injection_bandwidth = 1.6e9\n"
	 "ejection_bandwidth = 1.6e9\n"
	 "latency = 7e-6\n"
	 "link_latency = 0\n"
	 "loopback_bandwidth = 1.6e9\n"
	 "loopback_latency = 7e-6\n"
	 "send_overhead = 0\n"
	 "recv_overhead = 0\n"
	 "eager_limit = 1e18\n"
	 "tx_inflight = 1\n"
	 "rx_inflight = 1\n"
	 "send_order = staggered\n"
	 "blend_rate = 1.2e9\n"
	 "mapping = linear\n"},
	{"here", "this machine: every rank on one node of 2 cores, shared memory",
	 /* Measured here: `bench/here_calibrate.sh` (ROUNDS=5) on 2026-12-16,
	  * this 2-core EPYC VM, Open MPI 4.1.4, vader with single-copy off as
	  * the test suite runs it; `mpirun -np R compsched-mpi calibrate -p
	  * 1024x768` five times for each R = 2..8, the medians (the runs are in
	  * BENCHMARKS.md, the here platform).  At R = 2: ping-pong latency
	  * 4.18e-7 s (runs 4.12e-7 to 4.22e-7), bandwidth 1.96e10 B/s (1.90e10
	  * to 1.97e10), blend 2.94e10 B/s of input (2.79e10 to 3.05e10).  (The
	  * machine is not what it was when first measured: 4.27e-7 s, 8.02e9
	  * B/s, 2.2e10 B/s; the earlier executor's binary gave 2.0e10 B/s too.)
	  * Every rank on one node: messages cross the node's loopback, which
	  * the ranks share as they share memory bandwidth and the cores that
	  * copy; blends share the two cores.
	  *
	  * loopback_by_ranks: the aggregate rate of all R ranks exchanging half
	  * a 1024x768 rgba32f image (6291456 B) each way in pairs at once
	  * (calibrate's B_exchange), which falls as the ranks outnumber the
	  * cores: a message through vader's shared segment moves only while its
	  * sender and its receiver copy, each on a core, and a waiting rank
	  * still takes its turn (a ping-pong of two ranks falls from 1.96e10
	  * B/s to 2.3e9 when six others wait, calibrate at R = 8).  The model
	  * does not derive this from the scheduler: it takes the measured rate
	  * (medians; the runs spread by up to 2.2 times, at R = 3).  Beyond R =
	  * 8 the last entry holds (not measured).  The network fields are not
	  * used by a one-node machine and repeat the loopback's.  vader's eager
	  * limit is 4 KiB (btl_vader_eager_limit, `ompi_info --all`).
	  *
	  * loopback_per_rank: a message through the shared segment is copied
	  * in by its sender and out by its receiver, each on its own turn of
	  * the cores, so a rank's messages share its part of the node's
	  * copying (2 x the loopback / R), not the whole loopback.  Without it
	  * the rank with the largest footprint of a sparse stage took the
	  * whole node's rate, and `here` calibrated in the same round gave
	  * 0.29 to 0.53 of compsched-mpi's measured time on the bricks scene,
	  * 0.40 to 0.84 with it (BENCHMARKS.md, the here platform on sparse
	  * images, 2026-12-22).  The part is derived from
	  * loopback_by_ranks, not fitted: calibrate's B_sendrecv at R (a
	  * ping-pong of two ranks while the others wait) measures it directly,
	  * 2.58e9 and 2.66e9 B/s at R = 8 in two runs that day, against 2 x
	  * 1.05e10 / 8 and 2 x 1.12e10 / 8 = 2.6e9 and 2.8e9 from the same
	  * runs' B_exchange.
	  *
	  * loopback_latency_by_ranks: a round of all R ranks exchanging 8
	  * bytes in pairs at once (calibrate's l_exchange, 500 rounds), the
	  * medians of `ROUNDS=3 bench/here_calibrate.sh` on 2026-12-22 (the
	  * runs in bench/results/here_calibrate-2026-12-22.tsv; the rates above
	  * are 2026-12-16's).  A message waits for its receiver's turn on a
	  * core: 0.51 us at R = 2, 18.1 us at R = 8, where the ping-pong of two
	  * ranks alone (loopback_latency) is 0.42 us at every R.
	  *
	  * loopback_alltoall_by_ranks: the loopback when every rank sends to
	  * all the others at once (calibrate's B_alltoall, a one-round direct
	  * send's pattern) moves a different amount from pairs: the medians of
	  * B_alltoall / B_exchange per round of `ROUNDS=5
	  * bench/here_calibrate.sh` on 2026-12-16 (e79ca59; the runs in
	  * bench/results/here_calibrate.tsv, BENCHMARKS.md "Later, and by
	  * pattern"): 0.831, 1.008, 1.372, 1.289, 1.238, 1.298 at R = 3..8,
	  * each times loopback_by_ranks' entry (those runs' own exchange
	  * medians are not the entries above, so the ratio, taken within each
	  * round, is what carries over).  From 5 ranks on all to all moves
	  * more (with every rank a partner of every other, any two ranks that
	  * share the cores have work); at 3 less (in pairs the odd rank waits
	  * and the pair has both cores).
	  *
	  * copy_rate: one core's memcpy of 2^20 rgba32f pixels (calibrate's
	  * B_copy at R = 2, best of 7), the median of five runs on 2026-12-22,
	  * 2.87e10 B/s (2.71e10 to 2.91e10; three runs an hour earlier gave
	  * 3.60e10 to 3.79e10): compsched-mpi packs a message of more than 16
	  * runs at about this rate before it posts it (kernel.h).
	  *
	  * loopback_progress = both: a message above vader's eager limit
	  * moves only while its sender is inside MPI (bench-mpi-progress on
	  * 2026-12-24, best of 30 rounds, twice: two ranks exchanging 2.64 MB
	  * against 0.51 MB in 60 and 108 us a round take 161 and 260 us when
	  * each computes 100 us after its receive, 659 and 660 us at 300 us;
	  * bench/results/mpi-progress-2026-12-24.txt, BENCHMARKS.md), and only
	  * while its receiver is: a 1 MiB message between two ranks alone
	  * takes 46 us (median of 200 rounds), 269 us when the sender computes
	  * 200 us after its post and 268 us when the receiver does
	  * (bench-mpi-compute, 2026-12-25, bench/results/mpi-compute-2026-12-25.txt).
	  *
	  * blend_run_cost: the kernel writes a record's output into the held
	  * image at the record's pixels, cold since the composite before, and
	  * each run of a source starts on lines no prefetcher has fetched: the
	  * 81 stage-1 records of 2-3 swap, binary swap, radix-k and direct
	  * send at N = 4 to 8 on the bricks take 43.3 to 49.9 ns more a run
	  * with their output range cold than in cache (least squares through
	  * the origin; four runs of bench/record_runs.sh on 2026-12-25, median
	  * 48.9, bench/results/record-runs-2026-12-25.txt), what calibrate's
	  * B_blend, streaming dense buffers, does not see.
	  *
	  * blend_cost = joins: blend_rate is calibrate's two dense sources; a
	  * record of k dense sources took 1.49, 1.58 and 1.77 times its input
	  * bytes at that rate for k = 3, 4 and 8 (bench-blend-sources,
	  * 2026-12-24, bench/results/blend-sources-2026-12-24.tsv), the
	  * kernel's k - 1 joins 2 (k - 1) / k = 1.33, 1.5 and 1.75; and the
	  * compositor's records of four sparse sources on the bricks cost the
	  * same per input byte whatever their overlap (BENCHMARKS.md, "What a
	  * record costs on the bricks", 2026-12-25). */
	 "name = here\n"
	 "topology = crossbar\n"
	 "ranks_per_node = 1048576\n"
	 "cores_per_node = 2\n"
	 "link_bandwidth = 1.96e10\n"
	 "injection_bandwidth = 1.96e10\n"
	 "ejection_bandwidth = 1.96e10\n"
	 "latency = 4.18e-7\n"
	 "link_latency = 0\n"
	 "loopback_bandwidth = 1.96e10\n"
	 "loopback_latency = 4.18e-7\n"
	 "loopback_by_ranks = 2:1.9e10 3:1.61e10 4:1.26e10 5:7.14e9 6:8.24e9 7:6.31e9 8:6.99e9\n"
	 "loopback_alltoall_by_ranks = 3:1.338e10 4:1.27e10 5:9.796e9 6:1.062e10 7:7.812e9 8:9.073e9\n"
	 "loopback_per_rank = yes\n"
	 "loopback_progress = both\n"
	 "blend_cost = joins\n"
	 "blend_run_cost = 4.8e-8\n"
	 "loopback_latency_by_ranks = 2:5.1e-7 3:5.43e-6 4:5.71e-6 5:1.22e-5 6:1.27e-5 7:1.71e-5 8:1.81e-5\n"
	 "send_overhead = 0\n"
	 "recv_overhead = 0\n"
	 "eager_limit = 4096\n"
	 "tx_inflight = 0\n"
	 "rx_inflight = 0\n"
	 "send_order = plain\n"
	 "blend_rate = 2.94e10\n"
	 "copy_rate = 2.87e10\n"
	 "mapping = linear\n"},
};

size_t cs_platform_preset_count(void) { return sizeof presets / sizeof presets[0]; }

const char *cs_platform_preset_name(size_t i)
{
	return i < cs_platform_preset_count() ? presets[i].name : NULL;
}

const char *cs_platform_preset_summary(size_t i)
{
	return i < cs_platform_preset_count() ? presets[i].summary : NULL;
}

/* "xt4, fat-tree, ...": the presets' names for messages, into list. */
static const char *preset_list(char *list, size_t cap)
{
	list[0] = 0;
	for (size_t i = 0; i < cs_platform_preset_count(); i++) {
		strncat(list, i ? ", " : "", cap - strlen(list) - 1);
		strncat(list, presets[i].name, cap - strlen(list) - 1);
	}
	return list;
}

enum cs_status cs_platform_preset(const char *name, cs_platform **out, struct cs_err *err)
{
	char list[256];
	*out = NULL;
	for (size_t i = 0; i < cs_platform_preset_count(); i++)
		if (strcmp(presets[i].name, name) == 0)
			return cs_platform_parse(presets[i].text, presets[i].name, out, err);
	return cs__fail(err, CS_EINVAL,
	                "unknown platform '%s' (presets: %s; or a platform file)", name,
	                preset_list(list, sizeof list));
}

enum cs_status cs_platform_open(const char *name, cs_platform **out, struct cs_err *err)
{
	char list[256];
	*out = NULL;
	for (size_t i = 0; i < cs_platform_preset_count(); i++)
		if (strcmp(presets[i].name, name) == 0)
			return cs_platform_preset(name, out, err);
	FILE *f = fopen(name, "rb");
	if (!f) /* neither a preset nor a readable file: name both */
		return cs__fail(err, CS_EINVAL,
		                "platform '%s': not a preset (%s) and not a readable file", name,
		                preset_list(list, sizeof list));
	fclose(f);
	return cs_platform_load(name, out, err);
}
