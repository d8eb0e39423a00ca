from pregrasp_cli.cli import main

main()
