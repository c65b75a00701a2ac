cell: &a [*a]
queue: {bound: 99999999999999999999}
