// quadsim command line (stub; subcommands land with the foundation issue).
int main() { return 0; }
