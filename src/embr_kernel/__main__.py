from embr_kernel.cli.main import main

main()
