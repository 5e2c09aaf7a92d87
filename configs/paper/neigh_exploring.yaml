# Paper Fig. neigh, the reference line: the whole swarm forced to explore (P_U = N, no
# discovery, no recruitment; robots still return to the nest with p_return).
experiment: neigh_exploring
seeds: 6
game: none
locked: exploring
t_max: 4000
record_contacts: true
