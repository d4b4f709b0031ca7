// ibl: the command line. A table of thin subcommands, one file each.
#include <cstdio>
int main() { std::puts("ibl: under construction"); return 0; }
