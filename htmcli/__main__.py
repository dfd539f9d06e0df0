from htmcli.app import main

main()
